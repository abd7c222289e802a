"""IMAP: the supervisor (thesis chapter 2)."""
