"""Networks (Flax linen modules with frozen-dataclass configurations)."""
