"""The persistent compilation cache a command or job turns on: where it lives and what it keeps."""

from __future__ import annotations

import jax

from motorsynergy.rollouts.dispatch import compilation_cache_dir, use_compilation_cache


def test_the_cache_keeps_every_program_however_fast_it_compiles(monkeypatch, tmp_path) -> None:
    # a learner's eager initialisation compiles dozens of 20-30 ms programs: JAX's threshold would store none
    before = (jax.config.jax_compilation_cache_dir, jax.config.jax_persistent_cache_min_compile_time_secs)
    monkeypatch.delenv("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", raising=False)
    monkeypatch.setenv("JAX_COMPILATION_CACHE_DIR", str(tmp_path / "xla"))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)
    try:
        use_compilation_cache()  # JAX is imported here: the settings are updated in place
        assert jax.config.jax_persistent_cache_min_compile_time_secs == 0.0
        assert jax.config.jax_compilation_cache_dir == str(tmp_path / "xla") == compilation_cache_dir()
    finally:
        jax.config.update("jax_compilation_cache_dir", before[0])
        jax.config.update("jax_persistent_cache_min_compile_time_secs", before[1])


def test_the_cache_folder_follows_xdg_cache_home(monkeypatch, tmp_path) -> None:
    monkeypatch.delenv("JAX_COMPILATION_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert compilation_cache_dir() == str(tmp_path / "motorsynergy" / "xla")
