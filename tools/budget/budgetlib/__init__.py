"""make budget: budgets.yaml read and checked (spec), figures measured (sources), the table (report)."""
