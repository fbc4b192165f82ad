"""The processor on a board: the ULX3S (LFE5U-85F) top level, its PLL and its DVI serializers."""
