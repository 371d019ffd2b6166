"""The benchmark: versioned suites, methods, scorecards (docs/benchmark.md)."""
