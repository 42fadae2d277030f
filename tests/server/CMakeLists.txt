# Server tests (coming).
