//! Outputs: (being written)
