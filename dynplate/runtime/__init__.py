"""What every layer runs on: library versions, compiled programs kept between processes, JAX's
compilation cache, progress bars and signal handling. No physics."""
