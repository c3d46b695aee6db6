"""Motor-synergy analysis of (episodes, time, joints) arrays: numpy/scipy only, no RL code.

Public entry points::

    spatiotemporal_synergy(x), spatial_synergy(x), temporal_synergy(x)
                                                      one decomposition -> R² curves, W, C, reconstructions
    spatial_synergy(x, method="nmf", split=...)       non-negative synergies, one fit per k (nmf)
    synergy_count(vaf, channel_vafs)                  how many synergies: VAF, per-channel VAF, knee
    synergy_similarity(w_a, w_b)                      matched cosine similarity and its shuffled baseline
    area_under_curve(r2), reference_simpson_weights(n) areas with the papers' Simpson weights
    analyze_array(x, kind, start=, length=, align_joint=)  the generic tool on any data
    analysis_settings(agent)                          per-agent window rules of the three papers
    analyze_run(run_dir), analyze_experiment(dir)     synergy.csv per run (the reference *_all_surface.csv)
    summarize_experiment(dir)                         per-run and across-run summaries
    import_legacy(folder, results)                    the reference system's collected data -> run folders

The reference rules these follow are summarised in docs/reference.md ('Simpson weights', 'Synergy settings
table', 'Trial and summary statistics').

See ``docs/synergy.md`` for every formula and where the papers' R² differs from the standard VAF.
"""

from __future__ import annotations

from motorsynergy._lazy import lazy_attributes

#: name -> module: the API loads lazily (scipy takes a second), so that ``motorsynergy --help`` can build the
#: analysis flags from :class:`AnalysisSettings` without it.
_WHERE = {
    "SYNERGY_COLUMNS": "analysis",
    "CheckpointSynergy": "analysis",
    "analyze_array": "analysis",
    "analyze_checkpoint": "analysis",
    "analyze_experiment": "analysis",
    "analyze_run": "analysis",
    "area_under_curve": "area",
    "reference_simpson_weights": "area",
    "SynergyCount": "criteria",
    "synergy_count": "criteria",
    "SynergyDecomposition": "decompose",
    "spatial_synergy": "decompose",
    "spatiotemporal_synergy": "decompose",
    "temporal_synergy": "decompose",
    "import_legacy": "legacy",
    "parse_legacy_name": "legacy",
    "divergent_checkpoints": "performance",
    "performance_indices": "performance",
    "AnalysisSettings": "settings",
    "analysis_settings": "settings",
    "SynergySimilarity": "similarity",
    "synergy_similarity": "similarity",
    "summarize_experiment": "summary",
}

__all__ = [
    "SYNERGY_COLUMNS",
    "AnalysisSettings",
    "CheckpointSynergy",
    "SynergyCount",
    "SynergyDecomposition",
    "SynergySimilarity",
    "analysis_settings",
    "analyze_array",
    "analyze_checkpoint",
    "analyze_experiment",
    "analyze_run",
    "area_under_curve",
    "divergent_checkpoints",
    "import_legacy",
    "parse_legacy_name",
    "performance_indices",
    "reference_simpson_weights",
    "spatial_synergy",
    "spatiotemporal_synergy",
    "summarize_experiment",
    "synergy_count",
    "synergy_similarity",
    "temporal_synergy",
]

__getattr__ = lazy_attributes(__name__, _WHERE)
