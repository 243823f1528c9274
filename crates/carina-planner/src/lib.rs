//! carina-planner (being written).
