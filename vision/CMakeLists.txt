# pilelab_vision: filled by its issue
