"""Learning: the pretrained networks' accuracy and speed, the paper's Table I."""
