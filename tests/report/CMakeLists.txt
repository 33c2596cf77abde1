# tests for report (placeholder)
