//! Hole filling and fairing. (Being written.)
