//! The sans-IO helm (pHelmIvP-like) and its behaviors.
