//! The paper's Section 5 experiment. (Being written.)
