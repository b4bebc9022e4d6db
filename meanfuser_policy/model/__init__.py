"""The MeanFuser network and its math: codec, priors, MeanFlow objective, head, selectors, encoder."""
