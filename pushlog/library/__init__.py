"""The sequence library: the data model, its build from trials, and its on-disk store."""
