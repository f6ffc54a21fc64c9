"""The benchmark suite (installed as ``twolink_pin.benchmarks``; run by ``twolink bench``)."""
