"""Wall models: the generalised walls of Adami, Hu & Adams (2012) and the safety net
against wall penetration."""
