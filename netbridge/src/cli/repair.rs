//! `meshlam repair` (placeholder until its issue lands).
