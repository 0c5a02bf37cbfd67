//! Interval-programming (IvP) piecewise-linear objective functions, compatible with MOOS-IvP.
