"""Reliability and security: bad or hostile input refused in one line (issue 16)."""
