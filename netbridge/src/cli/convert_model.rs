//! `meshlam convert-model` (placeholder until its issue lands).
