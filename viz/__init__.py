"""meshcat views of recorded motion (installed as ``twolink_pin.viz``)."""
