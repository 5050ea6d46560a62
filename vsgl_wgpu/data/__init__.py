"""Data the package ships beside its code: the budget chooser's error model (apps/budget_model.py)."""
