//! `meshlam inspect` (placeholder until its issue lands).
