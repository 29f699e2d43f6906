//! Cross-crate integration tests for evojit.
