"""Language: the description grammar (docs/method.md#descriptions), sentences and bags of words."""
