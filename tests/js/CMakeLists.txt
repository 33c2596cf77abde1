# tests for js (placeholder)
