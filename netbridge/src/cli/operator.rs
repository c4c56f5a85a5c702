//! `meshlam operator` (placeholder until its issue lands).
