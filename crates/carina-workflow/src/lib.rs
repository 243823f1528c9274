//! carina-workflow (being written).
