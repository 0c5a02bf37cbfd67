//! Node records: the NODE_REPORT string format, parsing and extrapolation.
