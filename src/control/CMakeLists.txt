# Inferential control: the rigid-body loop closed on the observer's estimate of the POI, its
# stability on the true plant and the scenario runs (docs/method.md §8).
poise_layer(control DEPS poise_core poise_linalg poise_stage poise_ident poise_observer poise_validate)
