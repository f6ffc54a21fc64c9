"""The hostile-input corpus of issue 12: inputs a hostile user would try, each with the
clear refusal (or the right reading) it must get.  See :mod:`tests.hostile.corpus`."""
