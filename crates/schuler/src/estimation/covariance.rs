//! (in progress: the error-model and covariance-analysis work of issue 9)
