"""Ranking: how a generation is ranked, by a person or a measure (ranking), the person's
favourites (favourites), and the taste model learned from the person's rankings (taste)."""
