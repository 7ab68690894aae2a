//! Run records (placeholder while the crate is written).
