"""The paper's extras of a sweep with a ``paper:`` block: Table 1, the comparison table, the cost of certified safety."""
