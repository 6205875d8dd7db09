"""``selfdisc train``: settings, the training environments and wrappers, callbacks and the training loop."""
