from fabkit.cli import main

main()
