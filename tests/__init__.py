"""twolink-pin test suite."""
