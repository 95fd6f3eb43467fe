"""higsym."""
