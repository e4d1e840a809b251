"""The tests of terravolve, one package per stage of the code (tests/<stage>/ tests terravolve.<stage>)."""
