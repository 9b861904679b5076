"""One-off studies of a question (forms, losses, recipes, label noise); nothing here ships."""
