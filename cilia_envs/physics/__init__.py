"""Pure, batch-first physics models of vibrated ciliary walkers (no Gymnasium imports)."""
