# The pipelines (the measured-data chain, the demo): typed options in, typed results out, above
# the computations and below the files (io), the command line and Python.
poise_layer(pipeline DEPS poise_core poise_linalg poise_stage poise_ident poise_lab poise_observer poise_validate
            poise_control
            TEST_DEPS poise_stage poise_lab)
