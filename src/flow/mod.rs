//! Geometric flows of the paper's Section 6. (Being written.)
