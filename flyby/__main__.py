from flyby.cli import main

raise SystemExit(main())
