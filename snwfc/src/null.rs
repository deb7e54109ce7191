//! null: being written.
