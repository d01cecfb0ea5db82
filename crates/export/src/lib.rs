//! File exporters (being written).
