# tests for record (placeholder)
