//! Shared helpers for evojit benchmarks.
