"""Language: the description grammar (METHOD section 9), sentences and bags of words."""
