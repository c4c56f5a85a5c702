//! `meshlam pose` (placeholder until its issue lands).
