//! Measurement routines (filled in below).
