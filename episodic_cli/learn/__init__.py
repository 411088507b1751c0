"""Recording demonstrations and learning an ASM from them (no UI, no physics imports)."""
