# armada_report: self-contained HTML report with SVG plots (placeholder).
