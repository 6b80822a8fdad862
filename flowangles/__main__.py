from flowangles.cli import main

raise SystemExit(main())
