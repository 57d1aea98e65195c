//! (in progress: the filter and smoother work of issue 9)
