"""The shipped profiles, installed as the data package terravolve.profiles."""
