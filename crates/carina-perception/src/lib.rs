//! carina-perception (being written).
