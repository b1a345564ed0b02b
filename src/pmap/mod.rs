//! The photon map: (being written)
