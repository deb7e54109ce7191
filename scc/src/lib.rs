//! scc (to be written)
