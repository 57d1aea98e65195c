//! Allan-variance noise analysis (to be written).
