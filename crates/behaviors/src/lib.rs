//! The sans-IO helm (pHelmIvP-like) and its behaviors.

pub mod node_record;
