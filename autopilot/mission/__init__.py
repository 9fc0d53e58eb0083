"""The mission: stored items, the upload/download protocol server, and the executive that flies them."""
