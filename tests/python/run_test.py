"""Runs one unittest test id (ctest's command for each Python test): exit 0 passed, 1 failed,
77 skipped (SKIP_RETURN_CODE: ctest reports it as skipped, not passed)."""
import sys
import unittest

suite = unittest.defaultTestLoader.loadTestsFromName(sys.argv[1])
result = unittest.TextTestRunner(verbosity=2).run(suite)
if not result.wasSuccessful():
    sys.exit(1)
sys.exit(77 if result.skipped and result.testsRun == len(result.skipped) else 0)
