"""Report: what people read. Functions of result dicts only; nothing here runs code."""
