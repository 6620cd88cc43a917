"""The world-frame HJB for one leg in a known current (docs/MODEL.md §5): state ``(x, y,
theta)``, numba sweeps, the leg cache and paired Monte Carlo of world-frame feedbacks.
Nothing is imported here, so that importing a submodule loads numba only where it needs
it; the public names are exported (lazily) by :mod:`auv_gym.hjb`."""
