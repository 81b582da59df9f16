# pilelab_calib: filled by its issue
