"""The machine under the package: kernel builds, BLAS threads, page cost, mutation tests."""
