# pilelab_render: filled by its issue
