"""Language: command templates, NER training and inference, and grounding of phrases (Sec. IV-A/B)."""
