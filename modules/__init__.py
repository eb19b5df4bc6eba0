"""Network roles (context encoder, actor, twin critics, recognizer): see issue 3."""
